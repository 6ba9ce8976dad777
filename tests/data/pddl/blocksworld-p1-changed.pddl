; Sussman's anomaly with a fourth block d; b starts on d; a new goal conjunct.
(define (problem sussman)
  (:domain blocksworld)
  (:objects a b c d - block)
  (:init (on c a) (ontable a) (on b d) (ontable d) (clear c) (clear b) (handempty))
  (:goal (and (on a b) (on b c) (on c d))))
