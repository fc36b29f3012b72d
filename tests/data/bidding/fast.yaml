# Agent "zeta" moves fast on this map (cost 1), agent "alpha" slowly (see slow.yaml).
map:
  speed: 2.0
  locations: {home: [0, 0], depot: [2, 0]}
agents:
  - id: zeta
    can: ["move * * *"]
    durations: fixed
