"""petriflow.sim"""
