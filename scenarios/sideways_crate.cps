# Issue 23, new controllers: slide a crate onto a place.  The one controller the
# robot knows, a push, drives along the line from the arm's base through the
# crate (toward it or away, at any angle from above), so a crate standing
# beside the place, across that line, cannot be pushed onto it by any variant.
# A stroke of the fingertips across the line (the `motion` skill, shaped by a
# search from the failure state) slides it there; physics decides whether it does.
scenario sideways_crate

type item

predicate at(o: item, l: location)  := near(o, l, 0.04)

action slide(o: item, from: location, to: location)
  controller push(target = o) {
    rate               = 5 cm/s in [1, 30]
    orientation        = 0 deg  in [0, 180]
    movement_magnitude = 0.1 m  in [0.02, 0.25]
  }
  pre at(o, from)
  eff at(o, to) and not at(o, from)

# A motion the robot has never used: by default the fingertips hover 4 cm above
# the target's top and stay there (a no-op); a search gives it its waypoints.
action stroke(o: item)
  controller motion(target = o) {
    x1      = 0 m    in [-0.15, 0.15]
    y1      = 0 m    in [-0.15, 0.15]
    z1      = 0.04 m in [-0.04, 0.04]
    x2      = 0 m    in [-0.15, 0.15]
    y2      = 0 m    in [-0.15, 0.15]
    z2      = 0.04 m in [-0.04, 0.04]
    opening = 0 m    in [0, 0.08]
    grip    = 20 N   in [5, 70]
    rate    = 5 cm/s in [1, 30]
  }

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.45, 0.00)
location loc_b = (0.55, 0.00)
location loc_c = (0.55, -0.12)

entity crate : item box(0.12, 0.12, 0.05)  mass 0.5  friction 0.3  at loc_a  color orange

goal at(crate, loc_b)

novelty aside "the crate stands beside the place, across the line from the arm's base" {
  crate.at = loc_c
}

novelty short_push "the push travels 30 % of what it is told: a longer push suffices" {
  controller slide.movement_magnitude *= 0.3
}

novelty anchored "the crate is 200 kg and grips the table: nothing the arm does moves it" {
  crate.mass = 200
  crate.friction = 5
}
