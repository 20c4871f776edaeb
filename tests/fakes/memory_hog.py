"""A planner that allocates memory until the limit stops it."""

blocks = []
while True:
    blocks.append(bytearray(50 * 1024 * 1024))
