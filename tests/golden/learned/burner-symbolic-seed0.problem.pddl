; problem burner, world: needs_button
(define (problem burner-needs_button)
  (:domain kitchen)
  (:objects
    cover - lid
    cup - container
    l_btn - button
    loc_a - location
    loc_c - location
    loc_d - location
    loc_e - location
  )
  (:init
    (= (total-cost) 0)
    (at burner loc_c)
    (at cover loc_a)
    (at cup loc_a)
    (at l_btn loc_d)
    (at r_btn loc_e)
    (covered cup)
    (is_visible burner)
    (is_visible cover)
    (is_visible cup)
    (is_visible l_btn)
    (is_visible r_btn)
    (lid_of cover cup)
    (reachable burner)
    (reachable cover)
    (reachable cup)
    (reachable l_btn)
    (reachable r_btn)
  )
  (:goal (cooking cup))
  (:metric minimize (total-cost))
)
