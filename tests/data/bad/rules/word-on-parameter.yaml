# rate is a speed: comparing it with a word means nothing
push:
  - when: {rate: "== fast"}
    then: stuck
