"""
The teaching console: a web page on localhost to demonstrate, watch and judge by hand.

Plain Python (no rclpy): :mod:`.session` holds the teaching state and validates every
request, :mod:`.images` keeps the world's pictures as PNG and maps table positions to
pixels, :mod:`.server` serves the page, a JSON API and a server-sent event stream. The
ROS side (subscriptions and service calls) is :mod:`pbd_sim.nodes.console_node`.
"""
from pathlib import Path

STATIC_DIR = Path(__file__).resolve().parent / "static"
