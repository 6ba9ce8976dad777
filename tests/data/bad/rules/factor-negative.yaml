# a push that carries its target backwards
push:
  - then: travel
    factor: -1.0
