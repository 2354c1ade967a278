# Fig. 12: stress resultants and stretches along the meridian of the nearly
# ideal elliptic canopy without a hole (N_cr = −0.002) at P = 0.1, 0.3 and 0.4.
tall = 1
load plotdir . '/common.gp'
figtitle = 'Fig. 12: elliptic canopy without a hole, N_{cr} = −0.002 (λ_θ not drawn in wrinkle zones)'
loads = '0.1 0.3 0.4'
prof(P) = dat('apex_P' . P)
load plotdir . '/distributions.gp'
