# Score-learning on Keane-Wolpin (algo=gac score=learned_kw, Table 1's "gac (learned)"): the
# generic values with a g_psi and a target rate for the 10-period, 25-feature model.
defaults:
  - learned
  - _self_
preset: kw                # which family these values are for (gac.settings.validation refuses the generic one on kw)
hidden_dim: 256           # g_E, g_L: 25 state features + 5 actions -> 256 x 2 -> 63
alpha_g: 0.02             # the 10-period bootstrap converges in ~1000 Eq. 4 steps at 0.02, ~3000 at
                          # the generic 0.005 (docs/kw.md)
