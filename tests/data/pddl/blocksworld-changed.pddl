; Blocksworld, genuinely changed: parameters renamed (?b, ?c) AND
; pick-up lost (handempty) from its precondition and gained (dusty ?b) as an effect,
; put-down is gone, a new action wipe exists, stack's ?y became a table-or-block,
; and a predicate dusty and a type surface were added.
(define (domain blocksworld)
  (:requirements :strips :typing :negative-preconditions)
  (:types block - surface surface)
  (:predicates
    (on ?x - block ?y - surface)
    (ontable ?x - block)
    (clear ?x - surface)
    (handempty)
    (holding ?x - block)
    (dusty ?x - block))
  (:action pick-up
    :parameters (?b - block)
    :precondition (and (clear ?b) (ontable ?b))
    :effect (and (not (ontable ?b)) (not (clear ?b)) (not (handempty)) (holding ?b) (dusty ?b)))
  (:action wipe
    :parameters (?b - block)
    :precondition (and (holding ?b) (dusty ?b))
    :effect (not (dusty ?b)))
  (:action stack
    :parameters (?b - block ?c - surface)
    :precondition (and (holding ?b) (clear ?c))
    :effect (and (not (holding ?b)) (not (clear ?c)) (clear ?b) (handempty) (on ?b ?c)))
  (:action unstack
    :parameters (?b - block ?c - block)
    :precondition (and (on ?b ?c) (clear ?b) (handempty) (not (dusty ?b)))
    :effect (and (holding ?b) (clear ?c) (not (clear ?b)) (not (handempty)) (not (on ?b ?c)))))
