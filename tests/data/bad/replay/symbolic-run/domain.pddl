; domain kitchen, compiled by cpsdsl from heavy_cover.cps
(define (domain kitchen)
  (:requirements :negative-preconditions :strips :typing)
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

  (:action cook
    :parameters (?c - container ?h - heater)
    :precondition (and
      (covered ?c)
      (on_burner ?c ?h)
      (prepped ?c))
    :effect (cooking ?c)
  )

  (:action cover_obj
    :parameters (?c - container ?k - lid ?h - heater)
    :precondition (and
      (lid_of ?k ?c)
      (on_burner ?c ?h)
      (reachable ?k)
      (not (covered ?c)))
    :effect (covered ?c)
  )

  (:action prep_food
    :parameters (?c - container)
    :precondition (and
      (shaken ?c)
      (not (covered ?c)))
    :effect (prepped ?c)
  )

  (:action push
    :parameters (?o - item ?from - location)
    :precondition (at ?o ?from)
    :effect (not (at ?o ?from))
  )

  (:action put_on_burner
    :parameters (?c - container ?h - heater)
    :precondition (and
      (prepped ?c)
      (not (covered ?c)))
    :effect (on_burner ?c ?h)
  )

  (:action shake
    :parameters (?o - item)
    :precondition (and
      (reachable ?o)
      (not (covered ?o)))
    :effect (shaken ?o)
  )

  (:action uncover_obj
    :parameters (?c - container ?k - lid ?l - location)
    :precondition (and
      (at ?c ?l)
      (covered ?c)
      (lid_of ?k ?c)
      (not (at ?k ?l)))
    :effect (not (covered ?c))
  )
)
