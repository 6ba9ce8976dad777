# push has no parameter `speed`
push:
  - when: {speed: "< 3 cm/s"}
    then: stuck
