# Issue 23, a discovery judged by the whole rest of the plan: cook, where the
# burner stands right behind the cup, on the line from the arm's base.
# Original: the default push takes the light cover off the cup and leaves it on
# the table short of the burner; the cup goes onto the burner, the cover onto the cup.
# Novelty: the cover is heavy.  A push away from the robot now moves it only when
# it goes far (Fact 1 of PHYSICS-NOTES), and then the cover lands on the burner:
# the push has done its step, but the cup put on the burner later rests on the
# cover.  Pushes that keep the cover short of the burner (toward the robot, or far
# at a steep angle) do both.
scenario burner_behind
use kitchen

robot panda at (0.0, 0.0)
table at (0.4625, 0.0) size (0.725, 0.9) height 0.625 friction 0.5

location loc_a = (0.45, 0.00)

entity cup    : container cylinder(r=0.035, h=0.08)  mass 1.0  friction 1.0  at loc_a  color blue
entity cover  : lid       box(0.09, 0.07, 0.02)      mass 0.3  friction 0.5  on cup    color green
entity burner : heater    plate(0.12, 0.12)          static  at (0.72, 0.00)  color red

goal cooking(cup)

novelty heavy "the cover is ten times heavier: only a long push away from the robot dislodges it" {
  cover.mass = 3.0
  cover.friction = 0.7
}
