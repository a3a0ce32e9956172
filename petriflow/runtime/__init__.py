"""petriflow.runtime"""
