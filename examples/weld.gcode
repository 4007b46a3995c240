; The seed's task: start at home, move to the table, weld a circle on the part, return home.
; Run it with:  cargo run --release -p paw -- send examples/weld.gcode
G21            ; millimetres
G90            ; absolute coordinates
G28            ; home X, Y, Z (no endstops: move to machine zero)
G0 Z10         ; lift the torch clear of the table
G0 X60 Y40     ; move to the part: the circle's start point
G1 Z2 F300     ; lower to welding height
M3 S1000       ; torch on (full power), once the torch is down
G4 P250        ; let the arc strike (250 ms)
G2 X60 Y40 I-20 J0 F600   ; weld a full circle of radius 20 around (40, 40)
M5             ; torch off after the circle's last step
G4 P250        ; let the pool settle
G0 Z10         ; lift
G28            ; back home
M18            ; motors off
M30            ; end of program
