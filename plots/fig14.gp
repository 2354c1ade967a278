# Fig. 14: ideal elliptic canopy with a hole at P = 0.3, isotropic (E h = 1) vs
# orthotropic (E_s h = 2, E_θ h = 1): (a) N_s, (b) λ_s along s.
load plotdir . '/common.gp'
fi = dat('elliptic_P0.3')
fo = dat('elliptic_orthotropic_P0.3')
set multiplot layout 1, 2 title 'Fig. 14: elliptic canopy with a hole, P = 0.3: isotropic vs orthotropic' font ',16'
cmd = ''; missing = ''
missing = miss(fi, 'isotropic'); missing = miss(fo, 'orthotropic')
set xlabel L_s
set key top left
set autoscale xfix
set title '(a) meridional stress resultant'
set ylabel L_Ns
cmd = add(fi, "u 1:7 w l ls 1 t 'isotropic'")
cmd = add(fo, "u 1:7 w l ls 2 t 'orthotropic'")
eval(panel(cmd))
cmd = ''
set title '(b) meridional stretch'
set ylabel L_ls
cmd = add(fi, "u 1:9 w l ls 1 t 'isotropic'")
cmd = add(fo, "u 1:9 w l ls 2 t 'orthotropic'")
eval(panel(cmd))
unset multiplot
