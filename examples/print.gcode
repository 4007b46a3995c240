; generated in the style of a slicer (PrusaSlicer-like header), hand-written for paw's examples
; layer_height = 0.2
M73 P0 R1                ; progress
M201 X1000 Y1000 Z200 E5000 ; sets maximum accelerations, mm/sec^2
M203 X200 Y200 Z12 E120  ; sets maximum feedrates, mm/sec
M204 S1000               ; acceleration
M104 S215                ; set extruder temp
M140 S60                 ; set bed temp
M190 S60                 ; wait for bed temp
M109 S215                ; wait for extruder temp
G21 ; set units to millimeters
G90 ; use absolute coordinates
M83 ; extruder relative mode
G28 ; home all axes
G1 Z0.2 F720
G1 X10 Y10 F6000
G92 E0
G1 X60 Y10 E2.49 F1500   ; purge line
G1 X60 Y10.4 E0.02
G1 X10 Y10.4 E2.49
G1 E-0.8 F2100           ; retract
;LAYER_CHANGE
;Z:0.2
G1 X30 Y30 F9000
G1 E0.8 F2100            ; unretract
M106 S255                ; fan on
G1 X50 Y30 E0.998 F1800
G1 X50 Y50 E0.998
G3 X30 Y50 I-10 J0 E1.567 ; half circle
G1 X30 Y30 E0.998
G1 E-0.8 F2100
;LAYER_CHANGE
;Z:0.4
G1 Z0.4 F720
M82                      ; absolute E from here
G92 E0
G1 X40 Y40 F9000
G1 X45.5 Y40 E0.27 F1800
G2 X45.5 Y40 I-5.5 J0 E2.0 ; full circle
M107
M104 S0
M140 S0
G1 Z10 F720
M84
