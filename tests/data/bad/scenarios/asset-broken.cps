# an asset file PyBullet cannot load (domains/broken.urdf is not well-formed XML)
scenario asset_broken
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity thing : item asset("broken.urdf")  mass 0.5  at loc_a
goal not at(thing, loc_a)
