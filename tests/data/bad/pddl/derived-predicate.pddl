; axioms are not read
(define (domain broken)
  (:requirements :strips :derived-predicates)
  (:predicates (p ?x) (q ?x))
  (:derived (q ?x) (p ?x))
  (:action a :parameters (?x) :precondition (q ?x) :effect (not (p ?x))))
