agents:
  - id: robot1
    can: ["move robot1 * *"]
  - id: robot1
    can: ["move robot1 * *"]
