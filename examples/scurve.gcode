; Jerk-limited motion: M871 sets the maximum jerk of X, Y and Z (mm/s³), so every linear move
; below runs as an S-curve — the acceleration ramps instead of jumping. Remove the M871 line
; (or write M871 S0) for the trapezoids paw runs otherwise.
G21 G90
M871 S10000
G1 X20 F6000       ; from rest along X
G1 X40 F3000       ; collinear and slower: the speed changes without a stop
G1 X60 F6000
G1 X5 F6000        ; a reversal: it stops at the junction
G1 X35 Y30 F4800   ; a diagonal: X and Y share the path's jerk
G1 X5 Y0
G1 Z4 F900
G1 Z0
G1 X0
