; A polyline with gentle corners (10° each): with junction deviation it never stops inside.
G21 G90
G0 X0 Y0
G1 X20 Y0 F3000
X39.7 Y3.5
X58.5 Y10.3
X75.8 Y20.3
X91.1 Y33.2
X103.9 Y48.5
M30
