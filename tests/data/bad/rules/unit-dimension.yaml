# rate is a speed, not a mass
push:
  - when: {rate: "< 3 kg"}
    then: stuck
