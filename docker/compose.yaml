# The SciRoc fleet as containers on one bridge network: the daemon, one agent per robot and
# the diners, and a one-shot parex-ctl that submits the 3-robot plan and follows it.
#   docker build -f docker/Dockerfile -t parex .   (from the repository root)
#   docker compose -f docker/compose.yaml up                               # multicast discovery
#   docker compose -f docker/compose.yaml --profile discovery-server up   # through a server
# With the discovery-server profile, set PAREX_DDS_PROFILE=/usr/share/parex/configs/dds/fastdds-discovery-compose.xml
# (the server is the `discovery` service); multicast is then not needed on the network.
x-parex: &parex
  image: parex
  networks: [fleet]
  environment:
    FASTRTPS_DEFAULT_PROFILES_FILE: ${PAREX_DDS_PROFILE:-/usr/share/parex/configs/dds/fastdds-udp.xml}
  restart: "no"

services:
  daemon:
    <<: *parex
    command: ["parex-executor", "--serve", "--name", "fleet", "--domain-id", "10", "--wait-agents", "4", "--time-scale", "0.2"]
  robot1:
    <<: *parex
    command: ["parex-agent", "--fleet", "configs/sciroc/fleet.yaml", "--id", "robot1", "--domain-id", "10", "--time-scale", "0.2"]
  robot2:
    <<: *parex
    command: ["parex-agent", "--fleet", "configs/sciroc/fleet.yaml", "--id", "robot2", "--domain-id", "10", "--time-scale", "0.2"]
  robot3:
    <<: *parex
    command: ["parex-agent", "--fleet", "configs/sciroc/fleet.yaml", "--id", "robot3", "--domain-id", "10", "--time-scale", "0.2"]
  diners:
    <<: *parex
    command: ["parex-agent", "--fleet", "configs/sciroc/fleet.yaml", "--id", "diners", "--domain-id", "10", "--time-scale", "0.2"]
  mission:
    <<: *parex
    depends_on: [daemon, robot1, robot2, robot3, diners]
    command: ["parex-ctl", "--domain-id", "10", "--daemon", "fleet", "--timeout", "30", "submit",
              "configs/sciroc/domain.pddl", "configs/sciroc/problem-3.pddl", "configs/sciroc/plan-3.plan", "--follow"]
  discovery:
    <<: *parex
    profiles: [discovery-server]
    command: ["fast-discovery-server", "-i", "0", "-l", "0.0.0.0", "-p", "11811"]

networks:
  fleet:
    driver: bridge
