; problem heavy_cover, world: heavier
(define (problem heavy_cover-heavier)
  (:domain kitchen)
  (:objects
    cover - lid
    cup - container
    loc_a - location
  )
  (:init
    (= (total-cost) 0)
    (at cover loc_a)
    (at cup loc_a)
    (covered cup)
    (is_visible cover)
    (is_visible cup)
    (lid_of cover cup)
    (reachable cover)
    (reachable cup)
  )
  (:goal (not (at cover loc_a)))
  (:metric minimize (total-cost))
)
