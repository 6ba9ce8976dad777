; problem light_cover, world: lighter
(define (problem light_cover-lighter)
  (:domain kitchen)
  (:objects
    burner - heater
    cover - lid
    cup - container
    loc_a - location
    loc_c - location
  )
  (:init
    (at burner loc_c)
    (at cover loc_a)
    (at cup loc_a)
    (covered cup)
    (is_visible burner)
    (is_visible cover)
    (is_visible cup)
    (lid_of cover cup)
    (powered burner)
    (reachable burner)
    (reachable cover)
    (reachable cup)
  )
  (:goal (cooking cup))
)
