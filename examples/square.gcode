; A square with rounded corners: the lookahead keeps the speed up through the gentle corners.
G21 G90
G0 X0 Y0
G1 X40 F3000
G3 X45 Y5 I0 J5
G1 Y40
G3 X40 Y45 I-5 J0
G1 X0
G3 X-5 Y40 I0 J-5
G1 Y5
G3 X0 Y0 I5 J0
M30
