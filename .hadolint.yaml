# hadolint settings for docker/Dockerfile (tests/test_dockerfile.py passes this file).
# Every finding fails, style included. No rule is ignored globally: the one justified
# exception (DL3008, apt version pins) is an inline pragma next to its reason.
failure-threshold: style
