{"domain": "blocksworld", "actions": []}
