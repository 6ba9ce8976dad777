# Library, a hidden rule: what counts as shaken.
# Original: a shake lifts the cup 10 cm and swings it 13 cm: shaken (lifted 3 cm).
# Novelty: the world counts the cup as shaken only once it has been carried at least
# 20 cm from where it stood -- a wider swing, which only the shake's amplitude gives.
scenario swing_to_shake
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup : container cylinder(r=0.035, h=0.08)  mass 0.3  friction 1.0  at loc_a  color blue

goal shaken(cup)

novelty wide_swing "the cup counts as shaken only once it has swung 20 cm from its place" {
  redefine shaken(o: item) := latched moved(o, 0.2)
}
