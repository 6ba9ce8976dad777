; domain kitchen, learned by cpsdsl (hand-written fixture in that shape)
(define (domain kitchen)
  (:requirements :strips :typing :negative-preconditions)
  (:types item heater button location - object
          container lid - item)
  (:constants burner - heater)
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
  ; learned: parent=push param=rate value=76.5 mode=focused episode=2 seed=0
  (:action push_rate_76_5
    :parameters (?x - item ?l - location)
    :precondition (and (handempty) (at ?x ?l))
    :effect (not (at ?x ?l)))
  ; learned: parent=push param=orientation value=90 mode=defocused episode=3 seed=0
  (:action push_orientation_90
    :parameters (?o - item ?from - location)
    :precondition (and (at ?o ?from) (handempty))
    :effect (and (not (at ?o ?from)) (holding ?o) (not (handempty))))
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
    :effect (pressed ?b))
  ; learned: parent=press param=force value=12.5 mode=defocused episode=4 seed=0
  (:action press_force_12_5
    :parameters (?b - button)
    :precondition (handempty)
    :effect (and (pressed ?b) (powered burner))))
