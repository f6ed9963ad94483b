# Lines that go slack and snap taut (issue 18): the issue's four-line Dyneema case as a
# fixture (data/) run through the case schema, and a coupled m2F11 run with a slackening
# line. Engine only, in process; about 15 s.
basintwin_add_test(slack_snap LABEL integration DEPS basintwin::sim nlohmann_json::nlohmann_json)
# The grid of 280 slack-snap runs behind docs/mooring.md's figures; about 10 s.
basintwin_add_test(slack_stress LABEL soak DEPS basintwin::mooring)
