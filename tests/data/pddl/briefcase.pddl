; Briefcase world (ADL): moving the briefcase moves everything inside it.
; Uses constants, quantifiers, conditional effects, equality, imply and or.
(define (domain briefcase)
  (:requirements :typing :adl)
  (:types place portable)
  (:constants case - portable home - place)
  (:predicates
    (at ?o - portable ?p - place)
    (in ?o - portable)
    (locked))
  (:action move
    :parameters (?from ?to - place)
    :precondition (and (at case ?from) (not (= ?from ?to)) (not (locked)))
    :effect (and (at case ?to) (not (at case ?from))
                 (forall (?o - portable)
                   (when (in ?o) (and (at ?o ?to) (not (at ?o ?from)))))))
  (:action put-in
    :parameters (?o - portable ?p - place)
    :precondition (and (at ?o ?p) (at case ?p) (not (in ?o)) (not (= ?o case)))
    :effect (in ?o))
  (:action take-out
    :parameters (?o - portable)
    :precondition (in ?o)
    :effect (not (in ?o)))
  (:action lock
    :parameters ()
    :precondition (or (at case home) (forall (?o - portable) (imply (in ?o) (at case home))))
    :effect (locked))
  (:action unlock
    :parameters ()
    :precondition (and (locked) (exists (?p - place) (at case ?p)))
    :effect (not (locked))))
