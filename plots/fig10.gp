# Fig. 10: maximal stress resultants (a) and stretches (b) along the meridian as
# functions of the load P, ideal parabolic canopy with a hole (sweep columns
# max_Ns, max_Ntheta, max_lambda_s, max_lambda_theta).
load plotdir . '/common.gp'
f = dat('sweep_parabolic_Ncr0')
set multiplot layout 1, 2 title 'Fig. 10: parabolic canopy with a hole, ideal membrane: maxima along the meridian' font ',16'
set xlabel 'load P'
set autoscale xfix
set key top left
cmd = ''; missing = ''
missing = miss(f, 'the load sweep')
set title '(a) maximal stress resultants'
set ylabel 'max N_s, max N_θ'
cmd = add(f, "u 1:5 w l ls 1 t 'max N_s'")
cmd = add(f, "u 1:6 w l ls 2 t 'max N_θ'")
eval(panel(cmd))
cmd = ''
set title '(b) maximal stretches'
set ylabel 'max λ_s, max λ_θ'
cmd = add(f, "u 1:7 w l ls 1 t 'max λ_s'")
cmd = add(f, "u 1:8 w l ls 2 t 'max λ_θ'")
eval(panel(cmd))
unset multiplot
