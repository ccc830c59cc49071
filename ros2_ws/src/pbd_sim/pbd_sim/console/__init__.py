"""
The teaching console: a web page on localhost to demonstrate, watch and judge by hand.

Plain Python (no rclpy): :mod:`.teaching_session` holds the teaching state, acts and
takes in what the graph sends, :mod:`.request_checks` validates every request,
:mod:`.shown_world` keeps what the world shows (scenes, pictures, pixels),
:mod:`.page_view` turns the state into the page's JSON, :mod:`.images` keeps the world's
pictures as PNG and maps table positions to pixels, :mod:`.server` serves the page, a
JSON API and a server-sent event stream. The ROS side (subscriptions and service calls)
is :mod:`pbd_sim.nodes.console_node`.
"""
from pathlib import Path

STATIC_DIR = Path(__file__).resolve().parent / "static"
