# 70 nested `exists`
scenario toy
type item
predicate at(o: item, l: location) := exists x0: item . exists x1: item . exists x2: item . exists x3: item . exists x4: item . exists x5: item . exists x6: item . exists x7: item . exists x8: item . exists x9: item . exists x10: item . exists x11: item . exists x12: item . exists x13: item . exists x14: item . exists x15: item . exists x16: item . exists x17: item . exists x18: item . exists x19: item . exists x20: item . exists x21: item . exists x22: item . exists x23: item . exists x24: item . exists x25: item . exists x26: item . exists x27: item . exists x28: item . exists x29: item . exists x30: item . exists x31: item . exists x32: item . exists x33: item . exists x34: item . exists x35: item . exists x36: item . exists x37: item . exists x38: item . exists x39: item . exists x40: item . exists x41: item . exists x42: item . exists x43: item . exists x44: item . exists x45: item . exists x46: item . exists x47: item . exists x48: item . exists x49: item . exists x50: item . exists x51: item . exists x52: item . exists x53: item . exists x54: item . exists x55: item . exists x56: item . exists x57: item . exists x58: item . exists x59: item . exists x60: item . exists x61: item . exists x62: item . exists x63: item . exists x64: item . exists x65: item . exists x66: item . exists x67: item . exists x68: item . exists x69: item . near(o, l, 0.05)
action push(o: item, from: location)
  controller push(target = o) {
    rate = 7 cm/s in [1, 150]
  }
  pre at(o, from)
  eff not at(o, from)
location loc_a = (0.5, 0.0)
entity box1 : item box(0.05, 0.05, 0.05) at loc_a
goal not at(box1, loc_a)
