# an asset file that is nowhere (pybullet_data has duck_vhacd.urdf)
scenario asset_missing
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity thing : item asset("duk_vhacd.urdf")  mass 0.5  at loc_a
goal not at(thing, loc_a)
