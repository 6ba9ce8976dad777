# Issue 22, generalisation: a heavy wide lid the robot has never seen (wider still than
# mixed_covers' wide cover) next to a light narrow one.  Planned with the knowledge of a
# mixed_covers run (`--knowledge RUN`), learned_wide holds for the new lid by what the
# camera sees, so the discovery is planned for it and the default push for the narrow
# cap: NOE 0.  Its original world (both light) needs no discovery at all.
scenario new_wide_cover
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.13)
location loc_b = (0.50, -0.13)

entity pot      : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity mug      : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_b  color blue
entity tray_lid : lid       box(0.15, 0.08, 0.02)      mass 0.5  friction 0.5  on pot  color red
entity cap      : lid       box(0.08, 0.07, 0.02)      mass 0.5  friction 0.5  on mug  color green

goal not at(tray_lid, loc_a) and not at(cap, loc_b)

novelty heavier "the new wide lid is heavy: the default push no longer dislodges it" {
  tray_lid.mass = 6.0
  tray_lid.friction = 0.7
}
