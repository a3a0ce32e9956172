"""petriflow.compile"""
