"""petriflow.nodes"""
