map:
  speed: 0.5
  locations: {home: [0, 0], depot: [2, 0]}
agents:
  - id: alpha
    can: ["move * * *"]
    durations: fixed
