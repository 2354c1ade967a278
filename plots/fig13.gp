# Fig. 13: ideal elliptic canopy with a hole at P = 0.3 under uniform and
# non-uniform pressure (the illustrative table of examples/data): (a) deformed
# meridians, (b) the meridional stress resultant N_s along s.
load plotdir . '/common.gp'
fu = dat('elliptic_P0.3')
fn = dat('elliptic_nonuniform_P0.3')
set multiplot layout 1, 2 title 'Fig. 13: elliptic canopy with a hole, P = 0.3: uniform vs non-uniform pressure' font ',16'
cmd = ''; missing = ''
missing = miss(fu, 'uniform'); missing = miss(fn, 'non-uniform')
set title '(a) meridians'
set xlabel L_r
set ylabel L_z
set size ratio -1
set key bottom left reverse Left samplen 2 font ',11'
cmd = add(fu, "u 3:2 w l ls 9 t 'undeformed'")
cmd = add(fu, "u 5:4 w l ls 1 t 'uniform'")
cmd = add(fn, "u 5:4 w l ls 2 t 'non-uniform'")
cmd = add(fu, "u (wz_x(5)):4 w p ls 10 " . (wrinkled(fu) ? "t 'wrinkle-zone boundary'" : 'notitle'))
cmd = add(fn, "u (wz_x(5)):4 w p ls 10 " . (!wrinkled(fu) && wrinkled(fn) ? "t 'wrinkle-zone boundary'" : 'notitle'))
eval(panel(cmd))
cmd = ''
set size noratio
set title '(b) meridional stress resultant'
set xlabel L_s
set autoscale xfix
set ylabel L_Ns
set key top left
cmd = add(fu, "u 1:7 w l ls 1 t 'uniform'")
cmd = add(fn, "u 1:7 w l ls 2 t 'non-uniform'")
eval(panel(cmd))
unset multiplot
