"""petriflow.graph"""
