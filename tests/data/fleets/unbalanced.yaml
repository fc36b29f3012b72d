agents:
  - id: robot1
    can: [move robot1
