; The same blocksworld with every parameter renamed.
(define (domain blocksworld)
  (:requirements :strips :typing)
  (:types block)
  (:predicates
    (on ?top - block ?below - block)
    (ontable ?b - block)
    (clear ?b - block)
    (handempty)
    (holding ?b - block))
  (:action pick-up
    :parameters (?b - block)
    :precondition (and (clear ?b) (ontable ?b) (handempty))
    :effect (and (not (ontable ?b)) (not (clear ?b)) (not (handempty)) (holding ?b)))
  (:action put-down
    :parameters (?b - block)
    :precondition (holding ?b)
    :effect (and (not (holding ?b)) (clear ?b) (handempty) (ontable ?b)))
  (:action stack
    :parameters (?top - block ?below - block)
    :precondition (and (holding ?top) (clear ?below))
    :effect (and (not (holding ?top)) (not (clear ?below)) (clear ?top) (handempty) (on ?top ?below)))
  (:action unstack
    :parameters (?top - block ?below - block)
    :precondition (and (on ?top ?below) (clear ?top) (handempty))
    :effect (and (holding ?top) (clear ?below) (not (clear ?top)) (not (handempty)) (not (on ?top ?below)))))
