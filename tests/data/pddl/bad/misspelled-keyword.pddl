(define (domain broken)
  (:predicates (p ?x))
  (:action a
    :parameters (?x)
    :precondtion (p ?x)
    :effect (not (p ?x))))
