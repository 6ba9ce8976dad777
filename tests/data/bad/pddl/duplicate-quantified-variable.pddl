; a quantifier binding one variable twice
(define (domain broken)
  (:requirements :strips :universal-preconditions)
  (:predicates (on ?x ?y) (done))
  (:action a :parameters ()
    :precondition (forall (?x ?y ?x) (on ?x ?y))
    :effect (done)))
