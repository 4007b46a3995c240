; A square's corners on a light, resonant printer (examples/shaping.toml): X is shaped (MZV at
; its 42 Hz), Y is not, and E has pressure advance against its 40 ms melt lag.
;   paw send examples/shaping.gcode --config examples/shaping.toml --plot square.png
; draws square-machine.png beside the job: X's carriage stops dead, Y's rings.
G21 G90 M83
G1 X20 E1 F3600
G1 Y20 E1
G1 E-2 F2400
G1 X0 Y0 F6000
G1 E2 F2400
G4 P200
