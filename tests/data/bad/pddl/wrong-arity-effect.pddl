; `clear` takes one argument
(define (domain broken)
  (:requirements :strips)
  (:predicates (clear ?x) (holding ?x))
  (:action pick
    :parameters (?x)
    :precondition (clear ?x)
    :effect (and (holding ?x) (not (clear ?x ?x)))))
