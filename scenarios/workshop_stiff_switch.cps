# A workshop bench: press the switch.  Novelty: a stiffer spring holds its
# plunger (detent 8 N -> 30 N).  The default press gives up at 15 N of contact
# force, before the plunger moves; a press with more force (a Δn variant of
# `force`) gets it in.
scenario workshop_stiff_switch
use workshop

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity btn1  : switch button(0.06)  static  at (0.45, -0.10)  color white
entity knob1 : dial   knob()        static  at (0.45, 0.15)   friction 1.0  color black

goal pressed(btn1)

novelty stiffer "a stiffer spring holds the switch: its plunger gives only at 30 N" {
  btn1.plunger.detent = 30
}
