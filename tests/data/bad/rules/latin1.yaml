# café: Latin-1, not UTF-8
push:
  - then: stuck
