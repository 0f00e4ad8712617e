"""Bags of the CurtainBot graph: record (rosbag2 MCAP through rosbags), read into time
series, analyse into a report with plots, replay onto the topics, and re-run the WBC core
over a bag's inputs (regression)."""
