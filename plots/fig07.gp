# Fig. 7: the wrinkle-zone size relative to the meridian length as a function
# of the load P, parabolic canopy with a hole, N_cr = 0, −0.01, −0.03, −0.05
# (the sweep tables' wrinkle_fraction column).
load plotdir . '/common.gp'
set title 'Fig. 7: wrinkle-zone size vs load (parabolic canopy with a hole)'
set xlabel 'load P'
set ylabel 'wrinkle-zone length / meridian length'
set logscale x
set format x '%g'
set autoscale xfix
set key top right
set yrange [0:*]
cmd = ''; missing = ''
ncr = '0 -0.01 -0.03 -0.05'
do for [i = 1:words(ncr)] {
    n = word(ncr, i)
    f = dat('sweep_parabolic_Ncr' . n)
    t = (n eq '0') ? '0 (ideal)' : '−' . n[2:]
    cmd = add(f, sprintf("u 1:4 w lp ls %d pt 7 ps 0.6 t 'N_{cr} = %s'", i, t))
    missing = miss(f, 'N_{cr} = ' . t)
}
eval(panel(cmd))
