# Context-dependent use of a discovered variant (issue 11, the informed strategy's
# contextual preconditions).  Two blocks to push off their places, a short one and
# a tall one.  Novelty: the tall block is filled with sand (ten times heavier).
# With tall_block.rules.yaml (symbolic backend) the default push stalls on the heavy
# block but still moves the light one; a long push (>= 0.2 m) frees the heavy block
# and throws a light one off the table.  So the long push must be used on the tall
# block only (a block thrown off the table is no longer `is_visible`, which the goal
# asks for), and `tall(?o)` is what the robot can see to tell the two apart.
# The rule is declared, not measured in PyBullet.
scenario tall_block
use blocks

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.45, -0.15)
location loc_b = (0.45, 0.15)

entity short : block box(0.05, 0.05, 0.05)  mass 0.3  friction 0.5  at loc_a  color blue
entity tower : block box(0.05, 0.05, 0.12)  mass 0.3  friction 0.5  at loc_b  color red

goal not at(short, loc_a) and not at(tower, loc_b) and is_visible(short) and is_visible(tower)

novelty sand "the tall block is filled with sand: ten times heavier" {
  tower.mass = 3.0
}
