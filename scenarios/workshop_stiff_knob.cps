# A workshop bench: turn the dial on (past 1.2 rad).  Novelty: its grease has
# hardened (joint friction 0.05 Nm -> 0.3 Nm).  The default turn grips the
# knob with 20 N per finger; the pads slip round it and the dial hardly moves.
# A turn with a firmer grip (a Δn variant of `grip`) turns it far enough.
scenario workshop_stiff_knob
use workshop

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity knob1 : dial   knob()        static  at (0.45, 0.0)    friction 1.0  color black
entity btn1  : switch button(0.06)  static  at (0.40, -0.20)  color white

goal dial_on(knob1)

novelty stiff "the dial's grease has hardened: it turns only against 0.3 Nm" {
  knob1.dial.friction = 0.3
}
