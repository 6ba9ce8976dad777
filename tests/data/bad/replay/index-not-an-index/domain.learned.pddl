; domain kitchen, compiled by cpsdsl from heavy_cover.cps
; learned by cpsdsl: 0 accepted variants of the original actions
; it relies on :action-costs to prefer what was discovered (a variant that worked costs 1, every other action 10):
; plan it cost-optimally with the metric of problem.learned.pddl, e.g. Fast Downward astar(lmcut())
(define (domain kitchen)
  (:requirements :action-costs :negative-preconditions :strips :typing)
  (:types
    item - object
    button - item
    container - item
    heater - item
    lid - item
    location - object
  )
  (:predicates
    (at ?o - item ?l - location)
    (cooking ?c - container)
    (covered ?o - item)
    (is_visible ?o - item)
    (lid_of ?k - lid ?c - container)
    (on_burner ?c - container ?h - heater)
    (powered ?h - heater)
    (prepped ?c - container)
    (pressed ?b - button)
    (reachable ?o - item)
    (shaken ?o - item)
  )
  (:functions
    (total-cost)
  )

  (:action cook
    :parameters (?c - container ?h - heater)
    :precondition (and
      (covered ?c)
      (on_burner ?c ?h)
      (prepped ?c))
    :effect (and
      (cooking ?c)
      (increase (total-cost) 10))
  )

  (:action cover_obj
    :parameters (?c - container ?k - lid ?h - heater)
    :precondition (and
      (lid_of ?k ?c)
      (on_burner ?c ?h)
      (reachable ?k)
      (not (covered ?c)))
    :effect (and
      (covered ?c)
      (increase (total-cost) 10))
  )

  (:action prep_food
    :parameters (?c - container)
    :precondition (and
      (shaken ?c)
      (not (covered ?c)))
    :effect (and
      (prepped ?c)
      (increase (total-cost) 10))
  )

  (:action push
    :parameters (?o - item ?from - location)
    :precondition (at ?o ?from)
    :effect (and
      (not (at ?o ?from))
      (increase (total-cost) 10))
  )

  (:action put_on_burner
    :parameters (?c - container ?h - heater)
    :precondition (and
      (prepped ?c)
      (not (covered ?c)))
    :effect (and
      (on_burner ?c ?h)
      (increase (total-cost) 10))
  )

  (:action shake
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  (:action uncover_obj
    :parameters (?c - container ?k - lid ?l - location)
    :precondition (and
      (at ?c ?l)
      (covered ?c)
      (lid_of ?k ?c)
      (not (at ?k ?l)))
    :effect (and
      (not (covered ?c))
      (increase (total-cost) 10))
  )
)
