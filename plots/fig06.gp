# Fig. 6: undeformed and deformed meridians of the parabolic canopy with a hole
# at P = 0.4, ideal (N_cr = 0) and nearly ideal (N_cr = −0.05) membranes; × marks
# the wrinkle-zone boundaries.
load plotdir . '/common.gp'
f0 = dat('parabolic_P0.4_Ncr0')
f5 = dat('parabolic_P0.4_Ncr-0.05')
set title 'Fig. 6: parabolic canopy with a hole, P = 0.4'
set xlabel L_r
set ylabel L_z
set size ratio -1
set key outside right top
cmd = ''; missing = ''
cmd = add(f0, "u 3:2 w l ls 9 t 'undeformed'")
cmd = add(f0, "u 5:4 w l ls 1 t 'deformed, N_{cr} = 0'")
cmd = add(f5, "u 5:4 w l ls 2 t 'deformed, N_{cr} = −0.05'")
cmd = add(f0, "u (wz_x(5)):4 w p ls 10 " . (wrinkled(f0) ? "t 'wrinkle-zone boundary'" : 'notitle'))
cmd = add(f5, "u (wz_x(5)):4 w p ls 10 " . (!wrinkled(f0) && wrinkled(f5) ? "t 'wrinkle-zone boundary'" : 'notitle'))
missing = miss(f0, 'N_{cr} = 0'); missing = miss(f5, 'N_{cr} = −0.05')
eval(panel(cmd))
