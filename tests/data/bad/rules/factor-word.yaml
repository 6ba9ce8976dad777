# a factor that is not a number
push:
  - then: travel
    factor: lots
