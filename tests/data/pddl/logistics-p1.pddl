; One package from a house in one city to a house in another.
(define (problem deliver-one)
  (:domain logistics)
  (:objects pkg - package
            truck1 truck2 - truck
            plane - airplane
            home1 home2 - location
            port1 port2 - airport
            city1 city2 - city)
  (:init (in-city home1 city1) (in-city port1 city1)
         (in-city home2 city2) (in-city port2 city2)
         (at pkg home1) (at truck1 home1) (at truck2 port2) (at plane port1)
         (= (road-length home1 port1) 3) (= (road-length port1 home1) 3)
         (= (road-length home2 port2) 5) (= (road-length port2 home2) 5)
         (= (total-cost) 0))
  (:goal (at pkg home2))
  (:metric minimize (total-cost)))
