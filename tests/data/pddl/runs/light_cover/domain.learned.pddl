; domain kitchen, compiled by cpsdsl from light_cover.cps
(define (domain kitchen)
  (:requirements :action-costs :negative-preconditions :strips :typing)
  (:types
    button - item
    container - item
    heater - item
    item - object
    lid - item
    location - object
  )
  (:predicates
    (at ?o - item ?l - location)
    (cooking ?c - container)
    (covered ?o - item)
    (is_visible ?o - item)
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

  ; learned: parent=push param=orientation value=120 mode=focused episode=15 seed=0
  (:action push_orientation_120
    :parameters (?o - item ?from - location)
    :precondition (at ?o ?from)
    :effect (and
      (not (at ?o ?from))
      (increase (total-cost) 10))
  )

  ; learned: parent=push param=orientation value=180 mode=focused episode=15 seed=0
  (:action push_orientation_180
    :parameters (?o - item ?from - location)
    :precondition (at ?o ?from)
    :effect (and
      (not (at ?o ?from))
      (increase (total-cost) 1))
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

  ; learned: parent=shake param=movement_magnitude value=0.01 mode=focused episode=1 seed=0
  (:action shake_movement_magnitude_0_01
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  ; learned: parent=shake param=movement_magnitude value=0.1067 mode=focused episode=1 seed=0
  (:action shake_movement_magnitude_0_1067
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  ; learned: parent=shake param=movement_magnitude value=0.2033 mode=focused episode=1 seed=0
  (:action shake_movement_magnitude_0_2033
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  ; learned: parent=shake param=movement_magnitude value=0.3 mode=focused episode=1 seed=0
  (:action shake_movement_magnitude_0_3
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  ; learned: parent=shake param=orientation value=0 mode=focused episode=5 seed=0
  (:action shake_orientation_0
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  ; learned: parent=shake param=orientation value=120 mode=focused episode=5 seed=0
  (:action shake_orientation_120
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  ; learned: parent=shake param=orientation value=180 mode=focused episode=5 seed=0
  (:action shake_orientation_180
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  ; learned: parent=shake param=orientation value=60 mode=focused episode=5 seed=0
  (:action shake_orientation_60
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  ; learned: parent=shake param=rate value=1 mode=focused episode=9 seed=0
  (:action shake_rate_1
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  ; learned: parent=shake param=rate value=100.3333 mode=focused episode=9 seed=0
  (:action shake_rate_100_3333
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  ; learned: parent=shake param=rate value=150 mode=focused episode=9 seed=0
  (:action shake_rate_150
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (and
      (shaken ?o)
      (increase (total-cost) 10))
  )

  ; learned: parent=shake param=rate value=50.6667 mode=focused episode=9 seed=0
  (:action shake_rate_50_6667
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
      (not (at ?k ?l)))
    :effect (and
      (not (covered ?c))
      (increase (total-cost) 10))
  )
)
