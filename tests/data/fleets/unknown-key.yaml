agents:
  - id: robot1
    can: ["move robot1 * *"]
    speed: 3
