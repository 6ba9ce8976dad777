# Library, an actuator change (the robot): a weaker arm.
# Original: a 1.5 kg cover, which the default push takes off the cup.
# Novelty: the arm's joints have a fifth of the Panda's torque.
scenario weak_arm
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 1.5  friction 0.5  on cup  color green

goal not at(cover, loc_a)

novelty weak "the arm's joints have a fifth of their torque" {
  robot.joint_torque = 0.2
}
