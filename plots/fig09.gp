# Fig. 9: stress resultants and stretches along the meridian of the ideal
# parabolic canopy with a hole at P = 0.01, 0.3 and 1.9.
tall = 1
load plotdir . '/common.gp'
figtitle = 'Fig. 9: parabolic canopy with a hole, ideal membrane (λ_θ not drawn in wrinkle zones)'
loads = '0.01 0.3 1.9'
prof(P) = dat('parabolic_P' . P . '_Ncr0')
load plotdir . '/distributions.gp'
