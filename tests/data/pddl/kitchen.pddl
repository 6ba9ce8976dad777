; domain kitchen, as a robot starts with it (hand-written in the shape cpsdsl emits)
(define (domain kitchen)
  (:requirements :strips :typing :negative-preconditions)
  (:types item heater button location - object
          container lid - item)
  (:predicates
    (at ?o - item ?l - location)
    (covered ?c - container)
    (on_burner ?c - container ?h - heater)
    (powered ?h - heater)
    (pressed ?b - button)
    (holding ?o - item)
    (handempty))
  (:action push
    :parameters (?o - item ?from - location)
    :precondition (and (at ?o ?from) (handempty))
    :effect (not (at ?o ?from)))
  (:action pick
    :parameters (?o - item ?l - location)
    :precondition (and (at ?o ?l) (handempty))
    :effect (and (holding ?o) (not (at ?o ?l)) (not (handempty))))
  (:action place_on_burner
    :parameters (?c - container ?h - heater)
    :precondition (holding ?c)
    :effect (and (on_burner ?c ?h) (handempty) (not (holding ?c))))
  (:action press
    :parameters (?b - button)
    :precondition (handempty)
    :effect (pressed ?b)))
