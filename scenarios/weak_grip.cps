# Library, an actuator change (the robot's gripper), an unsolvable control.
# Original: the cup is shaken (grasped from above, lifted, swung).
# Novelty: the fingers close with 1 N instead of 20: the 0.3 kg cup slides out of
# every grasp, whatever the shake's rate, angle or amplitude.
scenario weak_grip
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup : container cylinder(r=0.035, h=0.08)  mass 0.3  friction 1.0  at loc_a  color blue

goal shaken(cup)

novelty weak_grip "the gripper closes with 1 N per finger" {
  robot.grip_force = 1 N
}
