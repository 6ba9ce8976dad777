# `when` is a list, not a mapping
push:
  - when: [target.mass, ">= 3"]
    then: stuck
