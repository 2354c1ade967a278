# The 3x2 panels of Figs. 9 and 12: N_s, N_θ (left) and λ_s, λ_θ (right) along
# the undeformed meridian s at three loads; λ_θ is not drawn inside wrinkle zones
# (the wrinkled column), where it is nonphysical. × marks the zone boundaries.
# The calling script sets: figtitle, loads (three words), prof(P) (the table of
# load P), and loads common.gp itself.
set multiplot layout 3, 2 title figtitle font ',16'
set xlabel L_s
set autoscale xfix
# One row: the key is opaque and, wrapped onto two rows, hid the top of the
# curves (Fig. 12(e)); the short title 'zone end' keeps the three entries narrow.
set key top left horizontal maxcols 3 maxrows 1 nobox samplen 2 width -1 reverse Left font ',12'
# Room above the curves for the key.
set offsets graph 0, graph 0, graph 0.3, graph 0
do for [i = 1:3] {
    P = word(loads, i)
    f = prof(P)
    cmd = ''; missing = ''
    set title sprintf('(%c) P = %s, stress resultants', 96 + 2 * i - 1, P)
    set ylabel L_N
    cmd = add(f, "u 1:7 w l ls 1 t 'N_s'")
    cmd = add(f, "u 1:8 w l ls 2 t 'N_θ'")
    cmd = add(f, "u (wz_x(1)):8 w p ls 10 " . (wrinkled(f) ? "t 'zone end'" : 'notitle'))
    missing = miss(f, 'P = ' . P)
    eval(panel(cmd))
    cmd = ''
    set title sprintf('(%c) P = %s, stretches', 96 + 2 * i, P)
    set ylabel L_l
    cmd = add(f, "u 1:9 w l ls 1 t 'λ_s'")
    cmd = add(f, "u 1:($11 == 1 ? NaN : $10) w l ls 2 t 'λ_θ'")
    eval(panel(cmd))
}
unset multiplot
