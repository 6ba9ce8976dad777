# one rule where a list of rules is expected
push:
  when: {target.mass: ">= 3"}
  then: stuck
