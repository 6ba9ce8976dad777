; Logistics with action costs: trucks drive inside a city, airplanes fly
; between airports; every action costs one, driving costs the road length.
(define (domain logistics)
  (:requirements :strips :typing :action-costs)
  (:types truck airplane - vehicle
          package vehicle - physobj
          airport - location
          location city)
  (:predicates
    (in-city ?l - location ?c - city)
    (at ?o - physobj ?l - location)
    (in ?p - package ?v - vehicle))
  (:functions (total-cost) - number
              (road-length ?from ?to - location) - number)
  (:action load
    :parameters (?p - package ?v - vehicle ?l - location)
    :precondition (and (at ?v ?l) (at ?p ?l))
    :effect (and (not (at ?p ?l)) (in ?p ?v) (increase (total-cost) 1)))
  (:action unload
    :parameters (?p - package ?v - vehicle ?l - location)
    :precondition (and (at ?v ?l) (in ?p ?v))
    :effect (and (not (in ?p ?v)) (at ?p ?l) (increase (total-cost) 1)))
  (:action drive
    :parameters (?t - truck ?from ?to - location ?c - city)
    :precondition (and (at ?t ?from) (in-city ?from ?c) (in-city ?to ?c))
    :effect (and (not (at ?t ?from)) (at ?t ?to) (increase (total-cost) (road-length ?from ?to))))
  (:action fly
    :parameters (?a - airplane ?from ?to - airport)
    :precondition (at ?a ?from)
    :effect (and (not (at ?a ?from)) (at ?a ?to) (increase (total-cost) 10))))
