# push has the role `target`, not `object`
push:
  - when: {object.mass: ">= 3"}
    then: stuck
