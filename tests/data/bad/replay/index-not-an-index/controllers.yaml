controllers:
  cook:
    skill: wait
    base: cook
    settings: {}
    cost: 10
  cover_obj:
    skill: pick_place
    base: cover_obj
    settings: {}
    cost: 10
  prep_food:
    skill: wait
    base: prep_food
    settings: {}
    cost: 10
  push:
    skill: push
    base: push
    settings:
      rate: 7.0
      orientation: 0.0
      movement_magnitude: 0.13
    cost: 10
  put_on_burner:
    skill: pick_place
    base: put_on_burner
    settings: {}
    cost: 10
  shake:
    skill: shake
    base: shake
    settings:
      rate: 7.0
      orientation: 90.0
      movement_magnitude: 0.13
    cost: 10
  uncover_obj:
    skill: uncover
    base: uncover_obj
    settings: {}
    cost: 10
