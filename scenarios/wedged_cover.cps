# Two parameters at once (issue 11, the informed strategy's joint search).
# Original: the heavy_cover world, whose default push takes the cover off the cup.
# Novelty: the cover is heavy and wedged; with wedged_cover.rules.yaml (symbolic
# backend) it comes off only when pushed steeply from above (100-140 deg) AND
# far (0.20-0.27 m).  Every variant of one parameter through the default fails,
# on the Δn grid and on any finer grid along it: only a search over a pair finds it.
# The rule is declared, not measured in PyBullet; in PyBullet this is heavy_cover.
scenario wedged_cover
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup  color green

goal not at(cover, loc_a)

novelty wedged "the cover is heavy and wedged: only a steep, long push frees it" {
  cover.mass = 6.0
  cover.friction = 0.7
}
