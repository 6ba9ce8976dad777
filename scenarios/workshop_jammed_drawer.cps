# A workshop bench: open the drawer.  Novelty: the drawer's runners are
# jammed (joint friction 2 N -> 70 N).  The default pull holds the tab with
# 20 N per finger, which the pads' friction turns into about 40 N of pull:
# the tab slides out of the fingers and the drawer stays shut.  Nothing is
# scripted: a pull with a firmer grip (a Δn variant of `grip`) gets it open.
scenario workshop_jammed_drawer
use workshop

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity drawer1 : cabinet drawer()  static  at (0.50, 0.15)   friction 1.0  color brown
entity knob1   : dial    knob()    static  at (0.45, -0.15)  friction 1.0  color black

goal drawer_open(drawer1)

novelty jammed "the drawer's runners are jammed: it slides only against 70 N" {
  drawer1.slide.friction = 70
}
