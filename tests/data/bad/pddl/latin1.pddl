; café
(define (domain d) (:predicates (p)))
